"""Unicycle behaviours and the go-to-goal / avoid-obstacle / follow-wall hybrid automaton, and the navigation node."""
