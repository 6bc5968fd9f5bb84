"""Scenes as data: catalog, procedural generation, relocation, meshes, JSON storage."""
