"""The end-to-end layer (Sections 6.2-6.3 of the paper): the last centimetres from the gripper camera.

* :mod:`.labels`: the five moves and the labelling rule (which move reduces the error, from the
  known poses of the gripper and the target);
* :mod:`.targets`: the shipped targets (the oven's heat button, the cup, the bottle, the pen):
  where each is, the approach direction, where the robot stands;
* :mod:`.collect`: ``kejia collect``: gripper-camera pictures round a target in the simulator,
  labelled and randomised (background, light, camera mount), into an HDF5 file;
* :mod:`.dataset`: that file's schema, written and read (and checked);
* :mod:`.network`: ``g(I_t, a_{t-1})``, the AlexNet-style CNN of Fig. 3;
* :mod:`.train`: ``kejia train``: training and fine-tuning, a validation split;
* :mod:`.servo`: Algorithm 3 as a motion primitive (one move per control step, stop on contact),
  with :mod:`.guard`, the confidence guard that hands back to RRT planning;
* ``weights/``: the committed weights of the shipped targets and their provenance.

Everything but :mod:`.labels` and :mod:`.guard` needs torch; :mod:`.collect` needs the simulator.
"""
