"""Prioritized planning: one arm's least tour first, the other arm's least plan around it."""
