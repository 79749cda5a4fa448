"""Small helpers with no geometry in them: atomic writes, content hashing, disk caches."""

from meshae.utils.atomic import atomic_write_bytes, atomic_write_text, atomic_path
from meshae.utils.cache import content_hash, NpzCache

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_path", "content_hash", "NpzCache"]
