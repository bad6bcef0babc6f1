"""Bring-up of the project's graphs: launch files only (share/adaptive_nav_bringup/launch/)."""
