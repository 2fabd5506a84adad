"""Diffusion Policy baseline (Chi et al. 2023): FiLM-conditioned 1D U-Net denoiser, DDPM/DDIM, EMA."""
