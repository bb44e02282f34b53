"""The conformance suite: every rule of the step model (src/pickplan/task/step_model.py) stated
once, as a table of small cases (cases.py), and every implementation of the step model held
to the same cases (test_conformance.py: the encodings, pickplan's own grounding and searches,
the task compiler, the exhaustive reference; test_validator_rules.py: the validator)."""
