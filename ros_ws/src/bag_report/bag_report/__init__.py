"""HTML report of a recorded run (see README: "The run report")."""
