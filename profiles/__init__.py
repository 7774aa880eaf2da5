"""The robots and motions shipped with motionkit, installed with it as package data
(``motionkit._profiles``). Reach them with :func:`motionkit.shipped`; ``motionkit shipped --copy
DIR`` copies them where the README's commands can use them."""
