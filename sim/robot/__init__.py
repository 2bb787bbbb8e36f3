"""What the simulated robot can command and sense: :class:`~sim.robot.robot.Robot` (controllers,
joint readings, cameras, laser, odometry, the hand), its hardware faults, kinematics, the arm's
collision checker and RRT motion planning."""
