"""One folder per agent (LeRobot layout): configuration_<name>.py (`XConfig`), modeling_<name>.py (`XPolicy`),
optionally processor_<name>.py; `common/` holds what they share, and `factory` finds them by that naming."""
