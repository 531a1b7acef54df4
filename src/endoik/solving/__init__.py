"""The solve: problem, continuation method (10), step rules, solution and status."""
