"""Plans from any moment of another plan: the scene at a step, and the events that change it."""
