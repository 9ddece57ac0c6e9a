"""Experiment folders: their format (spec), the runner that fills them, the report that reads them."""
