"""The life wing."""
