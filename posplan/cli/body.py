"""``posplan body``: the figure a user gets (paper §2.1: the human figure, Tables 1–2).

It shows the joints (name, parent, degrees of freedom, maximal and comfortable limits), the
totals of degrees of freedom with and without the hands, the segment masses and the world
positions of the control points in the neutral standing posture. ``--json`` prints it as one
JSON object; otherwise it prints a table and writes a picture of the standing figure (front
and side). Bad measures exit 2 with one line naming the field.
"""

from __future__ import annotations

import argparse
import json
import sys

from posplan.cli.arguments import EXIT_OK, Subparsers, add_command, add_json_option, number

#: Where the picture goes without ``--picture``, in the current folder.
DEFAULT_PICTURE = "posplan-body.png"


def add_body_command(sub: Subparsers) -> None:
    """Add ``body`` to the ``posplan`` command's subparsers."""
    help_text = "show the human figure: joints, limits, degrees of freedom, masses, points"
    p = add_command(sub, "body", help_text, cmd_body)
    p.add_argument(
        "--stature",
        type=number,
        metavar="M",
        help="stature in metres (default: the population median, or --percentile)",
    )
    p.add_argument(
        "--mass",
        type=number,
        metavar="KG",
        help="body mass in kilograms (default: the median, or --percentile)",
    )
    who = p.add_mutually_exclusive_group()
    who.add_argument(
        "--sex",
        choices=("male", "female"),
        help="the de Leva segment table and ANSUR II population (default: male)",
    )
    who.add_argument(
        "--percentile",
        type=number,
        metavar="P",
        help="stature and mass at this percentile (0 < P < 100) of the male ANSUR "
        "II population; --stature and --mass override either",
    )
    add_json_option(p, "print the figure as JSON")
    p.add_argument(
        "--picture",
        metavar="PATH",
        help=f"write the picture here (default without --json: {DEFAULT_PICTURE}; "
        "with --json, only when given)",
    )


def cmd_body(args: argparse.Namespace) -> int:
    # Imported here: numpy and matplotlib would slow every other posplan command's start.
    from posplan.body.kinematics import Pose
    from posplan.body.model import build_body
    from posplan.body.picture import check_target, draw_figure
    from posplan.body.report import figure_json, figure_table

    body = build_body(args.stature, args.mass, args.sex or "male", args.percentile)
    pose = Pose(body, body.neutral())
    picture = args.picture or (None if args.json else DEFAULT_PICTURE)
    if picture is not None:
        check_target(picture)  # before any output, so that a bad path prints only the error
    if args.json:
        sys.stdout.write(json.dumps(figure_json(body, pose), indent=1) + "\n")
    else:
        sys.stdout.write(figure_table(body, pose) + "\n")
    if picture is not None:
        print(f"wrote {draw_figure(pose, picture)}", file=sys.stderr)
    return EXIT_OK
