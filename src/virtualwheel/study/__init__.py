"""Parameter studies: many samples, each pour and press run once, on Dask."""
