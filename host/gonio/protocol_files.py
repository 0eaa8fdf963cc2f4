"""Where the host finds the protocol's source of truth (protocol/ of the repository,
or GONIO_PROTOCOL_DIR for an installation elsewhere)."""
from __future__ import annotations

import os
from pathlib import Path

PROTOCOL_DIR = Path(os.environ.get("GONIO_PROTOCOL_DIR", Path(__file__).resolve().parents[2] / "protocol"))
EDS_PATH = PROTOCOL_DIR / "gonio.eds"
STREAM_PATH = PROTOCOL_DIR / "sample_stream.toml"
VECTORS_DIR = PROTOCOL_DIR / "vectors"

if not EDS_PATH.exists():  # fail at import with the remedy, not later with a confusing KeyError
    raise FileNotFoundError(f"the object dictionary {EDS_PATH} is missing; set GONIO_PROTOCOL_DIR to the "
                            f"directory holding gonio.eds and sample_stream.toml")
