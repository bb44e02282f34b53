"""The user's inputs: the scene file (today's parts on a cell) and the cell file (robots and grid)."""
