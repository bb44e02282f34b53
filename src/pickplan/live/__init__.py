"""The live cell: the scene at any moment of a plan, and the events that change it (for replanning)."""
