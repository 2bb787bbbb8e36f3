"""The web viewer of episode records: ``kejia view EPISODE``, ``kejia run ... --view`` (live)."""
