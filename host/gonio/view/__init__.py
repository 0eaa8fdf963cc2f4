"""The interactive viewer of measurements (gonio view, gonio measure --view): a local web page
served by server.py from the JSON that data.py makes of reduced, raw and pab-opto files."""
