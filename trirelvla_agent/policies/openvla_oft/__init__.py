"""OpenVLA-OFT baseline (Kim, Finn, Liang 2025): parallel decoding of an action chunk with an L1 objective."""
