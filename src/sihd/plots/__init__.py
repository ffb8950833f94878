"""Figures, drawn from results (never recomputing them); one module per report."""
