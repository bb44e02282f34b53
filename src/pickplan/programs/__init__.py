"""Robot programs and timed trajectories from a plan (RAPID, URScript, CSV, JSON)."""

FORMATS = ("rapid", "urscript", "robotstudio", "csv", "json")  # programs.export.EXPORTERS renders each
