"""The sim wing."""
