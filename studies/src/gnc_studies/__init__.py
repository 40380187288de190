"""Studies that use the ground simulator but are not part of it.

The product (``ground_sim``: the simulator, the drivers, the table generators, the reports) never imports
this package; a test walks the imports to keep it so. What lives here answers a question about the design:
the per-cycle optimal allocation against the flight's look-up table, the comparison matrix of [B21] Table 5,
table lookup against a fresh LP, the target limit-cycle rate sweep, the truth-propagation bench.
"""
