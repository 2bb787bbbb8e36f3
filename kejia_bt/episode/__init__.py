"""Episode records: what a run did, tick by tick, in one versioned JSONL format.

``kejia run --log FILE.jsonl`` writes one (:class:`~kejia_bt.episode.record.EpisodeRecorder`);
the web viewer (``kejia view``), the replay (``kejia replay``) and the Groot2 export
(``--btlog``) read it. The format is specified by ``episode.schema.json`` beside this file
(JSON Schema, draft 2020-12), one schema per line; ``docs/episode.md`` explains it.
"""

from kejia_bt.episode.record import SCHEMA_PATH, VERSION, Episode, EpisodeError, EpisodeRecorder, load_episode

__all__ = ["SCHEMA_PATH", "VERSION", "Episode", "EpisodeError", "EpisodeRecorder", "load_episode"]
