"""SemanticVLA baseline: instruction-guided top-k visual token selection plus geometric query tokens."""
