# Parameters of the order intake node (launch_scripts/cell.sh passes this file).
intake:
  ros__parameters:
    catalog: ""        # path of a catalog YAML; "" = the built-in config/catalog.yaml
    max_items: 200     # larger orders are rejected
    order_id_memory_s: 86400.0  # a processed order id is remembered (duplicates rejected) this long
