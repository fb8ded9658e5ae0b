"""rerun recordings of runs: the recorder that observes both sides of the loop and steers
neither, its layout in the viewer, and recordings read back and drawn as a PNG."""

from haptics.recording.layout import blueprint
from haptics.recording.plot import plot_recording
from haptics.recording.readback import read_recording
from haptics.recording.recorder import SLIP_CHANNELS, BadRecordingPath, Recorder, check_path
from haptics.recording.scene import FACE_COLOURS

__all__ = [
    "FACE_COLOURS",
    "SLIP_CHANNELS",
    "BadRecordingPath",
    "Recorder",
    "blueprint",
    "check_path",
    "plot_recording",
    "read_recording",
]
