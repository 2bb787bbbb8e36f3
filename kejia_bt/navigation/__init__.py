"""Navigation: quadtree occupancy maps, GMapping-style SLAM, Monte Carlo localisation, A*, VFH*.

The simulator-independent core of KeJia's navigation module (paper Section 4.3.1). See
:mod:`kejia_bt.navigation.interfaces` for what a world must provide.
"""
