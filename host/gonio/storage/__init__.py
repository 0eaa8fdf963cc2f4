"""The project's files: the raw measurement (append-only, one group per sweep) and the
reduced BRTF.  Layouts in docs/formats.md."""
