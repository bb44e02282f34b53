"""Fast Downward and SymK: named configurations, planner processes, portfolios, the UP route."""
