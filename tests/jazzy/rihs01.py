"""The RIHS01 hash of a served `type_description_interfaces/TypeDescription`, computed as
rosidl_generator_type_description does; shared by the rclpy suite (support.py) and the Cyclone DDS
peer (tests/peers/cyclonedds_peer.py), which read the served description through different
clients but hash it alike. No dependency beyond the standard library."""

import json


def rihs01(description):
    """RIHS01 of a served `type_description_interfaces/TypeDescription`, computed as
    rosidl_generator_type_description does (JSON of the fields without defaults, `, `/`: `
    separators, SHA-256)."""
    import hashlib

    def individual(t):
        return {
            "type_name": t.type_name,
            "fields": [
                {
                    "name": f.name,
                    "type": {
                        "type_id": int(f.type.type_id),
                        "capacity": int(f.type.capacity),
                        "string_capacity": int(f.type.string_capacity),
                        "nested_type_name": f.type.nested_type_name,
                    },
                }
                for f in t.fields
            ],
        }

    d = {
        "type_description": individual(description.type_description),
        "referenced_type_descriptions": [individual(t) for t in description.referenced_type_descriptions],
    }
    text = json.dumps(d, ensure_ascii=True, separators=(", ", ": "))
    return "RIHS01_" + hashlib.sha256(text.encode("utf-8")).hexdigest()
