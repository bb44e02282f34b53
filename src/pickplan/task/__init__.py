"""The planning task: the step model's rules, and a scene resolved against its database."""
