"""Reading a Rerun recording back in tests: its chunks by entity path, and one component's values."""

from rerun.chunk import RrdReader


def read(path, blueprint: bool = False) -> dict:
    """{entity path: [record batch, ...]} of an .rrd file's recording (or, with ``blueprint``, of
    its one blueprint store)."""
    reader = RrdReader(str(path))
    store = None
    if blueprint:
        store, = reader.blueprints()
    out = {}
    for chunk in reader.stream(store=store):
        out.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return out


def column(batches, name) -> list:
    """Every value of component ``name`` over ``batches`` (the batches without it skipped)."""
    return [v for b in batches if name in b.schema.names for v in b.column(name).to_pylist()]
