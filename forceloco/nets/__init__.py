"""Networks: MLPs, the estimator, the IA VAE encoder, empirical normalizers."""
