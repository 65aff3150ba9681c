"""Demonstration datasets on disk: layout, writing, reading, validation, generation."""
