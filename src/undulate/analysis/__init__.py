"""Analysis: per-run reductions and sweep-level products; imports only the model and other analysis modules."""
