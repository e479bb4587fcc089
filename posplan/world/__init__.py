"""The world (DESIGN.md §9; paper Table 5, §3.2): task files, scenes of objects made of parts,
the spatial relations the rules query, collision, visibility and collision discovery.
"""
