"""Reading: every file format inscomp reads, one module each, all returning the same records.

Each reader converts to SI at the edge and returns an :class:`~inscomp.records.ImuRecord`
(IMU samples) or a :class:`~inscomp.records.GnssRecord` (GNSS epochs); its errors are one
:class:`~inscomp.errors.InputError` naming the file, the column and the line. Validation
(time base, gaps, saturation, sanity) is the next stage, :mod:`inscomp.validate`.

=====================  ===================================================================
module                 what it reads
=====================  ===================================================================
``io.formats``         :func:`detect_format` (the one detector) and the dispatchers
                       :func:`read_gnss` and :func:`read_nav_imu`
``io.table``           delimited text and Parquet tables: :func:`sniff_layout`,
                       :func:`read_table`, :func:`parse_time`, :func:`write_table`
``io.imu``             IMU tables: :func:`read_imu`, :func:`parse_accel_cols`,
                       :func:`imu_columns`
``io.gnss_table``      GNSS tables: :func:`read_gnss_csv`
``io.rtklib``          RTKLIB ``.pos`` solutions and raw IMU logs with their ``.tag``
``io.nmea``            NMEA 0183 logs
``io.ubx``             u-blox UBX logs
``io.rosbag``          ROS 1 and ROS 2 bags (``sensor_msgs/Imu``, ``NavSatFix``)
``io.chunked``         tables in chunks of rows (:class:`ChunkedTable`), the columnar reader
                       under :class:`ImuChunks` and the commands
``io._files``          the ``.gz``-aware openers and :func:`reading` (errors naming the file)
=====================  ===================================================================

A new format goes into a module of its own, returns one of the two records, opens its file
with :func:`open_text` / :func:`open_binary`, reads inside :func:`reading`, and gets a word
in :data:`FORMATS` and a rule in :func:`detect_format`.
"""

from inscomp.io._files import (
    is_gz,
    is_parquet,
    open_binary,
    open_text,
    parser_message,
    read_bytes,
    reading,
)
from inscomp.io.chunked import ChunkedTable, TableChunk, WholeFileNeeded
from inscomp.io.formats import (
    FORMAT_NAMES,
    FORMATS,
    GNSS_FORMATS,
    IMU_FORMATS,
    detect_format,
    read_gnss,
    read_nav_imu,
)
from inscomp.io.gnss_table import GNSS_COLUMNS, read_gnss_csv
from inscomp.io.imu import (
    ImuChunk,
    ImuChunks,
    imu_columns,
    parse_accel_cols,
    parse_gyro_cols,
    read_imu,
    require_profile,
    signed_column,
)
from inscomp.io.nmea import NmeaLog, read_nmea, read_nmea_log
from inscomp.io.rosbag import (
    IMU_TYPE,
    NAVSATFIX_TYPE,
    BagTopic,
    bag_topics,
    read_bag_imu,
    read_bag_navsatfix,
)
from inscomp.io.rtklib import RawImu, TimeTag, read_raw_imu, read_rtklib_pos, read_tag
from inscomp.io.table import (
    BAD_LINE_POLICIES,
    TableContents,
    TableWriter,
    TextLayout,
    column_kinds,
    listed_columns,
    parse_time,
    parse_time_and_note,
    read_table,
    read_table_contents,
    sniff_layout,
    table_columns,
    write_table,
)
from inscomp.io.ubx import UbxLog, read_ubx, read_ubx_log

__all__ = [
    # formats and dispatch
    "FORMATS", "FORMAT_NAMES", "GNSS_FORMATS", "IMU_FORMATS", "detect_format", "read_gnss",
    "read_nav_imu",
    # tables
    "BAD_LINE_POLICIES", "TextLayout", "TableContents", "sniff_layout", "read_table",
    "read_table_contents", "table_columns", "column_kinds", "parse_time",
    "parse_time_and_note", "write_table", "TableWriter", "listed_columns", "ChunkedTable",
    "TableChunk", "WholeFileNeeded",
    # IMU
    "read_imu", "imu_columns", "parse_accel_cols", "parse_gyro_cols", "signed_column",
    "require_profile", "ImuChunks", "ImuChunk",
    # GNSS and logs
    "GNSS_COLUMNS", "read_gnss_csv", "read_rtklib_pos", "RawImu", "TimeTag", "read_raw_imu",
    "read_tag", "NmeaLog", "read_nmea", "read_nmea_log", "UbxLog", "read_ubx", "read_ubx_log",
    "BagTopic", "bag_topics", "read_bag_imu", "read_bag_navsatfix", "IMU_TYPE", "NAVSATFIX_TYPE",
    # files
    "is_gz", "is_parquet", "open_text", "open_binary", "read_bytes", "reading",
    "parser_message",
]
