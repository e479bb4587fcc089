"""The ``posplan`` command line (DESIGN.md §10): one module per command group.

:mod:`~posplan.cli.entry` is the console script; it installs Ctrl-C and SIGTERM handling
before :mod:`~posplan.cli.main` builds the parser, so this ``__init__`` imports nothing.
:mod:`~posplan.cli.rules` holds ``check``, ``compile`` and ``fmt``; ``query``, ``body``,
``solvers``, ``scene`` and ``plan`` (with ``demo`` and ``explain``) have a module each;
:mod:`~posplan.cli.arguments` is the option scaffolding they share (with the exit codes),
:mod:`~posplan.cli.task_input` loads the task file a command names, and
:mod:`~posplan.cli.output_files` and :mod:`~posplan.cli.output_folder` write what they make.

May import: the pipeline and each stage's public functions. Nothing imports the cli.
"""
