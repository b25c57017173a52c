"""The run store (SQLite): :class:`evoforage.store.db.RunStore`."""

DEFAULT_DB = "runs/evoforage.db"
