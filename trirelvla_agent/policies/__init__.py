"""One folder per agent (LeRobot layout): configuration_<name>.py, modeling_<name>.py, processor_<name>.py."""
