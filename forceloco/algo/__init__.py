"""PPO with an auxiliary loss through a shared encoder, and its rollout storage."""
