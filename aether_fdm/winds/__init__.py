"""Wind fields: what the planner knows (forecasts) and what the aircraft flies in (truth)."""
