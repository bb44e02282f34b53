"""The task as a planner's input: PDDL from the templates, pickplan's own SAS grounding, and
planner output decoded back into steps."""

ENCODINGS = ("substep", "joint", "factored", "published")  # domains/README.md describes each
ENCODING_CHOICES = ("auto", *ENCODINGS)
