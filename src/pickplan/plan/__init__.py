"""The plan: plan.json, its independent check against the step model, and its timed motion."""

TIMINGS = ("scene", "limits")  # a step lasts the scene's step duration, or as little as the joint limits allow
