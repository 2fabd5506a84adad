"""Training of every agent: `csot-train` (cli), the trainer loop of the agents learned from demonstrations and its
checkpoints (trainer, checkpoint), and the runs of the agents that learn online from reward (online)."""
