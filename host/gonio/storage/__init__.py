"""The project's files: the raw measurement (append-only, one group per sweep) and the
reduced BRTF, and which kind of measurement input a file is (file_kind).  Layouts in
docs/formats.md."""
