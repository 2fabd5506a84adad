"""External suites under the CSOT Scene axis: `CSOT/MetaWorld-Scene-v0` (Meta-World v3) and
`CSOT/Fetch-Scene-v0` (Gymnasium-Robotics Fetch), built on the installed packages (optional extra `external`).

The ids are registered by `import csot_bench`; metaworld and gymnasium_robotics are imported only when an env is
made. This package never imports torch.
"""
