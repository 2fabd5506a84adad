"""Generic training for every registered agent: `csot-train` (cli), the trainer loop and its checkpoints."""
