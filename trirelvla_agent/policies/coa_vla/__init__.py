"""CoA-VLA baseline: a chain of affordances (object, grasp, spatial, movement) conditions the action policy."""
