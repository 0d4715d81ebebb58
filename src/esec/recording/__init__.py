"""Recordings: the observed geometry of every object in every frame, and its JSON form.

A recording is what a tracker, simulator or motion-capture pipeline hands to esec. The
package reads and writes the ``esec.recording/1`` JSON form (``docs/recording-format.md``;
plain ``.json`` or gzip ``.json.gz``), builds recordings from arrays for the Python API, and
enforces every bad-input rule of the format. Modules: ``objects`` (vocabulary, one object's
fields), ``model`` (:class:`Recording`, :class:`Frame`), ``validate`` (shared checks),
``parse`` (JSON reading), ``write`` (JSON writing), ``build`` (from arrays), ``datasets``
(folders of recordings).
"""

from esec.geometry import UP_AXES, Up
from esec.recording.build import recording_from_boxes, recording_from_points
from esec.recording.datasets import (
    DatasetFiles,
    dataset_files,
    dataset_paths,
    labelled_recording,
    not_a_recording,
    read_dataset,
)
from esec.recording.model import Frame, Recording
from esec.recording.objects import (
    DECLARED_ROLES,
    FORMAT,
    ObjectInfo,
    ObjectLike,
    Role,
    objects_with_roles,
)
from esec.recording.parse import read_recording, recording_from_json
from esec.recording.write import recording_to_json, write_recording

__all__ = [
    "DECLARED_ROLES",
    "FORMAT",
    "UP_AXES",
    "DatasetFiles",
    "Frame",
    "ObjectInfo",
    "ObjectLike",
    "Recording",
    "Role",
    "Up",
    "dataset_files",
    "dataset_paths",
    "labelled_recording",
    "not_a_recording",
    "objects_with_roles",
    "read_dataset",
    "read_recording",
    "recording_from_boxes",
    "recording_from_json",
    "recording_from_points",
    "recording_to_json",
    "write_recording",
]
