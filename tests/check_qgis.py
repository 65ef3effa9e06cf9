"""Opens an atoll.qgs with PyQGIS (headless) and prints, as JSON, what a user gets: each layer's
validity, CRS, renderer, opacity, stretch and metadata, the layer tree (order, groups,
visibility), the print layout's items, and statistics of the map as it opens (the visible
layers rendered to the PNG argv[2]) against the orthophoto and the height map rendered alone;
the layout is exported to argv[3] when given. Used by tests/products.rs; needs Debian's
python3-qgis (run with /usr/bin/python3) and numpy."""
import json
import os
import sys

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
import numpy as np  # noqa: E402
from qgis.core import (  # noqa: E402
    QgsApplication,
    QgsLayerTreeGroup,
    QgsLayoutExporter,
    QgsLayoutItemLegend,
    QgsLayoutItemMap,
    QgsLayoutItemPicture,
    QgsLayoutItemScaleBar,
    QgsMapRendererParallelJob,
    QgsMapSettings,
    QgsProject,
    QgsRasterLayer,
    QgsVectorLayer,
)
from qgis.PyQt.QtCore import QSize  # noqa: E402
from qgis.PyQt.QtGui import QImage  # noqa: E402

project_path, png_path = sys.argv[1], sys.argv[2]
layout_png = sys.argv[3] if len(sys.argv) > 3 else None
app = QgsApplication([], False)
app.initQgis()
project = QgsProject.instance()
ok = project.read(project_path)


def renderer_info(layer):
    r = layer.renderer()
    if r is None:
        return {}
    info = {"renderer": r.type()}
    if r.type() == "multibandcolor":
        bands = []
        for ce in [r.redContrastEnhancement(), r.greenContrastEnhancement(), r.blueContrastEnhancement()]:
            bands.append(
                None
                if ce is None
                else {"min": ce.minimumValue(), "max": ce.maximumValue(), "algorithm": int(ce.contrastEnhancementAlgorithm())}
            )
        info["stretch"] = bands
        info["alpha_band"] = r.alphaBand()
    if r.type() == "singlebandpseudocolor":
        shader = r.shader().rasterShaderFunction()
        items = shader.colorRampItemList()
        info["min"] = r.classificationMin()
        info["max"] = r.classificationMax()
        info["ramp"] = [[i.color.red(), i.color.green(), i.color.blue()] for i in items]
    return info


layers = {}
for layer in project.mapLayers().values():
    opacity = layer.renderer().opacity() if isinstance(layer, QgsRasterLayer) else layer.opacity()
    layers[layer.id()] = {
        "name": layer.name(),
        "valid": layer.isValid(),
        "crs": layer.crs().authid(),
        "source": layer.source(),
        "opacity": opacity,
        "abstract": layer.metadata().abstract(),
        **renderer_info(layer),
    }

root = project.layerTreeRoot()
# The layer panel top to bottom (QGIS draws the top one last), with groups and check boxes.
tree = []
for node in root.findLayers():
    parent = node.parent()
    tree.append(
        {
            "id": node.layerId(),
            "group": parent.name() if isinstance(parent, QgsLayerTreeGroup) and parent is not root else "",
            "checked": node.itemVisibilityChecked(),
        }
    )
groups = [c.name() for c in root.children() if isinstance(c, QgsLayerTreeGroup)]

# Each layer opened alone picks up the .qml beside it as its default style.
folder = os.path.dirname(os.path.abspath(project_path))
standalone = {}
for name, provider in [
    ("heightmap.tif", "gdal"),
    ("orthophoto.tif", "gdal"),
    ("footprint.tif", "gdal"),
    ("coastline.geojson", "ogr"),
]:
    path = os.path.join(folder, name)
    alone = QgsVectorLayer(path, name, provider) if provider == "ogr" else QgsRasterLayer(path, name, provider)
    standalone[name] = alone.renderer().type() if alone.isValid() and alone.renderer() else None

visible = [n.layer() for n in root.findLayers() if n.isVisible() and n.layer() is not None]


def render(layer_list, extent):
    settings = QgsMapSettings()
    settings.setLayers(layer_list)
    settings.setDestinationCrs(project.crs())
    settings.setBackgroundColor(__import__("qgis.PyQt.QtGui", fromlist=["QColor"]).QColor(255, 255, 255))
    settings.setExtent(extent)
    settings.setOutputSize(QSize(800, 560))
    job = QgsMapRendererParallelJob(settings)
    job.start()
    job.waitForFinished()
    return job.renderedImage()


def pixels(image):
    image = image.convertToFormat(QImage.Format_RGBA8888)
    ptr = image.constBits()
    ptr.setsize(image.height() * image.bytesPerLine())
    rows = np.frombuffer(ptr, np.uint8).reshape(image.height(), image.bytesPerLine())
    return rows[:, : image.width() * 4].reshape(image.height(), image.width(), 4)[:, :, :3].astype(float)


settings = QgsMapSettings()
settings.setLayers(visible)
settings.setDestinationCrs(project.crs())
extent = settings.fullExtent()
image = render(visible, extent)
image.save(png_path, "png")
shown = pixels(image)
by_id = {layer.id(): layer for layer in project.mapLayers().values()}
ortho = by_id.get("orthophoto_atoll_layer")
height = by_id.get("heightmap_atoll_layer")
ortho_alone = pixels(render([ortho], extent)) if ortho else None
height_opaque = None
if height is not None:
    saved = height.renderer().opacity()
    height.renderer().setOpacity(1.0)
    height_opaque = pixels(render([height], extent))
    height.renderer().setOpacity(saved)

# The island: where the orthophoto alone draws anything over the white background.
background = np.array([255.0, 255.0, 255.0])
island = np.any(np.abs(ortho_alone - background) > 0, axis=2) if ortho_alone is not None else None
luma = shown @ np.array([0.299, 0.587, 0.114])
stats = {"drawn_fraction": float(np.mean(np.any(np.abs(shown - background) > 0, axis=2)))}
if island is not None and island.any():
    stats["island_fraction"] = float(island.mean())
    stats["island_mean_luma"] = float(luma[island].mean())
    stats["island_dark_fraction"] = float(np.mean(luma[island] < 50))
    # How far the map as it opens is from the orthophoto alone and from the opaque height map.
    stats["distance_to_ortho"] = float(np.abs(shown - ortho_alone)[island].mean())
    stats["distance_to_heights"] = float(np.abs(shown - height_opaque)[island].mean())
    ortho_luma = ortho_alone @ np.array([0.299, 0.587, 0.114])
    stats["luma_correlation_with_ortho"] = float(np.corrcoef(luma[island], ortho_luma[island])[0, 1])

layout = project.layoutManager().layoutByName("atoll map")
layout_info = None
if layout is not None:
    items = {}
    for item in layout.items():
        if isinstance(item, QgsLayoutItemMap):
            items["map"] = {"layers_follow_project": not item.keepLayerSet(), "extent": [item.extent().xMinimum(), item.extent().yMinimum(), item.extent().xMaximum(), item.extent().yMaximum()]}
        elif isinstance(item, QgsLayoutItemLegend):
            items["legend"] = {"linked": item.linkedMap() is not None, "auto_update": item.autoUpdateModel()}
        elif isinstance(item, QgsLayoutItemScaleBar):
            items["scalebar"] = {"linked": item.linkedMap() is not None, "units_per_segment": item.unitsPerSegment(), "segments": item.numberOfSegments()}
        elif isinstance(item, QgsLayoutItemPicture):
            items["north_arrow"] = {"linked": item.linkedMap() is not None, "path": item.picturePath()}
    layout_info = {"pages": layout.pageCollection().pageCount(), "items": items}
    if layout_png:
        exporter = QgsLayoutExporter(layout)
        result = exporter.exportToImage(layout_png, QgsLayoutExporter.ImageExportSettings())
        layout_info["exported"] = result == QgsLayoutExporter.Success
        exported = QImage(layout_png)
        if not exported.isNull():
            px = pixels(exported)
            layout_info["non_white_fraction"] = float(np.mean(np.any(px < 250, axis=2)))

print(
    json.dumps(
        {
            "read": ok,
            "qgis": __import__("qgis.core").core.Qgis.QGIS_VERSION,
            "project_crs": project.crs().authid(),
            "absolute_paths": project.readBoolEntry("Paths", "/Absolute", True)[0],
            "layers": layers,
            "tree": tree,
            "groups": groups,
            "visible": [layer.id() for layer in visible],
            "standalone": standalone,
            "render": stats,
            "layout": layout_info,
        }
    )
)
sys.stdout.flush()
# PyQGIS 3.22 may crash while tearing down at exit (after everything above is printed): skip the
# teardown.
os._exit(0)
