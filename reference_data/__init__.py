"""The reference tables (the seed's tables and the published data, each with its citation header), shipped in
the wheel as package data of ``partflow.reference_data``: read them with
:func:`partflow.reference_tables.read_reference`."""
