"""The scenario ``posplan demo`` plans: the paper's table and block (Jung & Badler 1992, §1,
figure 1), shipped with the package as ``paper_table.toml`` (``examples/paper_table/task.toml``
links to it). Package data, read through :mod:`importlib.resources`; no code.

May import: nothing (package data).
"""
