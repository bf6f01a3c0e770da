"""Adapters that let other training stacks drive forceloco's env."""
