"""Property and closed-form models. Each module reads like the formulas it implements."""
