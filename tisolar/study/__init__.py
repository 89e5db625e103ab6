"""The study wing."""
