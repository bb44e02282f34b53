"""From a prepared task to a checked plan: the registry picks a strategy for what the user wants;
strategies combine pickplan's own searches (allocation, prioritized planning, batches) and
Fast Downward / SymK portfolios."""

PLANNERS = ("optimal", "fast", "anytime")  # what a user asks for; registry.CHOICES says how each is met
ROUTES = ("sas", "files", "up")  # how Fast Downward and SymK read the task: own grounding, PDDL files, UP Problem
