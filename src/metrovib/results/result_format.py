"""The format version of result files: written by every result file, checked by the reader.

A result file (``metrovib run``, :meth:`metrovib.Result.save`, ``metrovib propagate``) carries the
global attribute ``metrovib_format_version`` (an integer, ``docs/case-format.md``). It is raised
only when a change would make older readers misread a file (a variable renamed, a sign or unit
changed), not for added variables or attributes. A file without the attribute was written before
it existed and is version 1. :func:`check_result_format` refuses a newer file with a message
saying what the file has, what this metrovib reads and what to do.
"""

from __future__ import annotations

from ..errors import ResultFormatError

__all__ = ["RESULT_FORMAT_VERSION", "FORMAT_ATTRIBUTE", "RECEIVER_VARIABLES", "result_format_version",
           "check_result_format"]

#: the result file format this metrovib writes, and the newest it reads
RESULT_FORMAT_VERSION = 1
#: the global attribute that carries it
FORMAT_ATTRIBUTE = "metrovib_format_version"


def result_format_version(attrs) -> int:
    """The format version of a result file from its global attributes.

    Parameters
    ----------
    attrs : mapping
        The file's global attributes [-]; without ``metrovib_format_version`` the file is version 1.

    Returns
    -------
    int
        The format version [-].

    Raises
    ------
    ResultFormatError
        The attribute is not an integer >= 1.
    """
    raw = attrs.get(FORMAT_ATTRIBUTE, 1)
    try:
        version = int(raw)
    except (TypeError, ValueError):
        version = 0
    if version < 1 or version != raw:
        raise ResultFormatError(f"{FORMAT_ATTRIBUTE}: {raw!r} is not a format version "
                                f"(allowed: an integer >= 1)", key=FORMAT_ATTRIBUTE)
    return version


def check_result_format(attrs, path="") -> int:
    """Refuse a result file written in a newer format than this metrovib reads.

    Parameters
    ----------
    attrs : mapping
        The file's global attributes [-].
    path : str or pathlib.Path
        The file, for the message [-].

    Returns
    -------
    int
        The file's format version [-] (<= :data:`RESULT_FORMAT_VERSION`).

    Raises
    ------
    ResultFormatError
        The file's version is newer (or not a version at all).
    """
    version = result_format_version(attrs)
    if version > RESULT_FORMAT_VERSION:
        from .._version import __version__

        writer = attrs.get("metrovib_version", "a newer metrovib")
        raise ResultFormatError(
            f"{path}: {FORMAT_ATTRIBUTE} = {version}: the file was written by metrovib {writer} in result "
            f"format {version}; this metrovib ({__version__}) reads formats up to {RESULT_FORMAT_VERSION}. "
            f"Upgrade metrovib (pip install --upgrade metrovib) to read it.", key=FORMAT_ATTRIBUTE)
    return version


#: name -> (dims, units, long_name) of what :func:`metrovib.propagation.propagate` adds to a result
RECEIVER_VARIABLES = {
    "invert_force_per_metre": (("time", "x_node"), "N/m",
                               "force per metre entering the tunnel invert from the whole track, + downward"),
    "receiver_displacement": (("time", "receiver"), "m",
                              "vertical soil displacement at the receiver from its static state at t = 0, + downward"),
    "receiver_velocity": (("time", "receiver"), "m/s", "vertical soil velocity at the receiver, + downward"),
    "receiver_acceleration": (("time", "receiver"), "m/s^2",
                              "vertical soil acceleration at the receiver, + downward"),
    "receiver_x": (("receiver",), "m", "receiver position along the track"),
    "receiver_y": (("receiver",), "m", "receiver horizontal offset from the tunnel axis"),
    "receiver_z": (("receiver",), "m", "receiver height above the tunnel axis"),
    "receiver_building": (("receiver",), "1", "FTA building type at the receiver ('' for none)"),
    "receiver_building_method": (("receiver",), "1",
                                 "building adjustment method at the receiver: general, detailed ('' for none)"),
    "receiver_velocity_level": (("band", "receiver"), "dB re 1e-8 m/s",
                                "one-third-octave velocity level of the free field at the receiver"),
    "receiver_vdb": (("band", "receiver"), "VdB re 1 micro-inch/s",
                     "one-third-octave velocity level of the free field at the receiver"),
    "building_adjustment": (("band", "receiver"), "dB",
                            "FTA building adjustment per band, general or detailed method (0 without building)"),
    "floor_vdb": (("band", "receiver"), "VdB re 1 micro-inch/s",
                  "one-third-octave floor velocity level (free field + building adjustment)"),
    "floor_velocity_level": (("band", "receiver"), "dB re 1e-8 m/s",
                             "one-third-octave floor velocity level (free field + building adjustment)"),
    "floor_vdb_max": (("receiver",), "VdB re 1 micro-inch/s", "highest band floor level"),
    "receiver_fta_vdb": (("receiver",), "VdB re 1 micro-inch/s",
                         "FTA velocity level of the free field: maximum 1 s running rms"),
    "floor_fta_vdb": (("receiver",), "VdB re 1 micro-inch/s",
                      "FTA velocity level on the floor: receiver_fta_vdb + the flat adjustment (general), or of "
                      "the history through the per-band adjustments (detailed)"),
    "force_density": (("band",), "dB re 1 N/m^0.5", "FTA force density of the invert force"),
    "receiver_vlz_db": (("receiver",), "dB re 1e-6 m/s^2",
                        "GB 10070 Z vibration level VLz of the free field over the record"),
    "floor_vlz_db": (("receiver",), "dB re 1e-6 m/s^2",
                     "GB 10070 VLz on the floor: receiver_vlz_db + the flat adjustment (general), or of the "
                     "bands with the per-band adjustments (detailed)"),
    "floor_noise_db": (("band", "receiver"), "dB re 20 micro-Pa",
                       "unweighted ground-borne noise in the room per band: floor_vdb + 10 lg sigma + 10 lg(4 S / A) "
                       "- 5.6 dB over the noise bands (NaN outside them and without a building)"),
    "floor_gbn_dba": (("receiver",), "dB(A) re 20 micro-Pa",
                      "ground-borne noise: maximum 1 s running A-weighted level of the floor history over the "
                      "noise bands, radiated into the receiver's room (NaN without a building)"),
    "floor_gbn_fta_dba": (("receiver",), "dB(A) re 20 micro-Pa",
                          "ground-borne noise by FTA's conversion floor_fta_vdb + K (2018 Table 6-14; NaN without "
                          "a building)"),
    "receiver_fta_general_vdb": (("receiver",), "VdB re 1 micro-inch/s",
                                 "FTA general assessment at the receiver: rapid-transit base curve at the slant "
                                 "distance, speed and track-treatment adjustments (NaN outside 3.05-91.4 m)"),
    "floor_fta_general_vdb": (("receiver",), "VdB re 1 micro-inch/s",
                              "FTA general assessment on the floor: receiver_fta_general_vdb + the general "
                              "building adjustment"),
    "receiver_fta_general_distance": (("receiver",), "m",
                                      "slant distance from the track (the invert) to the receiver, of the FTA "
                                      "general assessment"),
    "substructure_force_change": (("band",), "dB",
                                  "band level of invert_force_per_metre minus that of the rigid-invert force"),
}
