"""Scenario YAML files shipped with the package (the diagrams/ folder)."""
