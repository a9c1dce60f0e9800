"""Helpers shared by every environment family."""
