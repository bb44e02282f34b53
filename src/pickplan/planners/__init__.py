"""From a prepared task to a checked plan: the registry picks a strategy for what the user wants;
strategies combine pickplan's own searches (allocation, prioritized planning, batches) and
Fast Downward / SymK portfolios."""

PLANNERS = ("optimal", "fast", "anytime")  # what a user asks for; registry.CHOICES says how each is met
ROUTES = ("sas", "files", "up")  # how Fast Downward and SymK read the task: own grounding, PDDL files, UP Problem
# Earlier planner names, and the engine that does the same (docs/planners.md, "Old names").
RENAMED_PLANNERS = {
    "split": "prioritized",
    "batched": "batches",
    "optimal-fd": "allocation-fd",
    "optimal-symk": "symk:bd,symk:bd-pre",
    "optimal-small": "symk:bd,fd:blind",
}
