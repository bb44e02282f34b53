"""The database: per arm where it reaches and with which joints, and the arms' pair distances;
read from the published CSV layout or pickplan's .npz, computed from robot models, compared."""
