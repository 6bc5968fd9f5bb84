"""Suites at scale: jobs, executors (local processes, Ray), the results store, leaderboard, compare.

Import-light on purpose: nothing here imports the simulator at module level, so worker processes
can set their thread limits before the renderer loads.
"""
