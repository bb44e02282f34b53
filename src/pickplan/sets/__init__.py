"""Benchmark sets: random and published instances of a cell, written as a folder of PDDL domain
and problem files, scenes and a manifest that planners, Downward Lab and pickplan run as it is."""
