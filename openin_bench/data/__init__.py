"""Packaged third-party data (see NOTICE): ProcTHOR tables, Housekeep votes, Kenney meshes."""
