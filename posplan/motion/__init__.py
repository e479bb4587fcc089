"""Charts of a plan's primitive motions over time (paper §3.1, the chart of primitive motions)."""
