"""The benchmark environment: suites, episodes, goals, survey, OpenINNav-v0."""
