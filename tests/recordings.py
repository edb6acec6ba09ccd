"""Reading a Rerun recording back in tests: its chunks by entity path, and one component's values."""

from rerun.chunk import RrdReader


def read(path) -> dict:
    """{entity path: [record batch, ...]} of an .rrd file."""
    out = {}
    for chunk in RrdReader(str(path)).stream():
        out.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return out


def read_blueprint(path) -> dict:
    """{entity path: [record batch, ...]} of the .rrd file's blueprint (its one blueprint store)."""
    reader = RrdReader(str(path))
    store, = reader.blueprints()
    out = {}
    for chunk in reader.stream(store=store):
        out.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return out


def column(batches, name) -> list:
    """Every value of component ``name`` over ``batches`` (the batches without it skipped)."""
    return [v for b in batches if name in b.schema.names for v in b.column(name).to_pylist()]
