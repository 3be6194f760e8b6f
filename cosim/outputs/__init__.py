"""What a run writes: atomic files, tables, summary.json and plots."""
