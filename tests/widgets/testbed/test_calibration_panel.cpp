#include <QCheckBox>
#include <QDir>
#include <QLabel>
#include <QMessageBox>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>

#include "testbed/camera_file.hpp"
#include "widgets/testbed/calibration_panel.hpp"

using cubeplan::widgets::CalibrationPanel;

namespace {

QStringList sampleImages() {
  const QDir dir(QStringLiteral(CUBEPLAN_TEST_DATA) + "/calib");
  QStringList files;
  for (const QString& f : dir.entryList({"left*.jpg"}, QDir::Files, QDir::Name))
    files << dir.filePath(f);
  return files;
}

}  // namespace

class TestCalibrationPanel : public QObject {
  Q_OBJECT

 private slots:
  // The 13 sample views: listed with their RMS, left02 marked worst, both verdicts say
  // "NOT enough"; dropping left02 recalibrates; saving writes both files.
  void calibratesTheSampleViews() {
    CalibrationPanel panel;
    panel.resize(1200, 900);
    panel.show();
    panel.findChild<QCheckBox*>("flagFixAspectRatio")->setChecked(true);
    const QStringList files = sampleImages();
    QCOMPARE(files.size(), 13);
    panel.addFiles(files);
    QTRY_VERIFY_WITH_TIMEOUT(panel.shownSnapshot() && !panel.shownSnapshot()->busy &&
                                 panel.shownSnapshot()->result &&
                                 panel.shownSnapshot()->views.size() == 13,
                             60000);
    QTableWidget* table = panel.viewTable();
    QCOMPARE(table->rowCount(), 13);
    QVERIFY(table->item(1, 0)->text().startsWith("left02.jpg (worst)"));
    QVERIFY(std::abs(table->item(1, 1)->text().toDouble() - 1.18) < 0.1);
    QVERIFY(
        panel.interactiveVerdictText().contains("NOT enough by OpenCV interactive-calibration"));
    QVERIFY(panel.rosVerdictText().contains("NOT enough by ROS camera_calibration"));
    QVERIFY(panel.intrinsicsText().contains("fx = 535."));
    QVERIFY(panel.intrinsicsText().contains("±"));
    QVERIFY(panel.intrinsicsText().contains("Linearity error (ROS)"));
    QVERIFY(std::abs(panel.shownSnapshot()->result->rms - 0.393) < 0.02);

    const QString shot = QDir::temp().filePath("cubeplan-calibration-panel.png");
    QVERIFY(panel.grab().save(shot));
    // The undistorted preview of the view on show.
    auto* undistorted = panel.findChild<QCheckBox*>("calibrationUndistorted");
    QVERIFY(undistorted->isEnabled());
    QVERIFY(panel.shownSnapshot()->currentUndistorted);
    undistorted->setChecked(true);
    QVERIFY(panel.grab().save(QDir::temp().filePath("cubeplan-calibration-undistorted.png")));
    undistorted->setChecked(false);

    const double before = panel.shownSnapshot()->result->rms;
    const auto serial = panel.shownSnapshot()->serial;
    panel.dropView(1);
    QTRY_VERIFY_WITH_TIMEOUT(panel.shownSnapshot()->serial > serial &&
                                 !panel.shownSnapshot()->busy &&
                                 panel.shownSnapshot()->views.size() == 12,
                             60000);
    QCOMPARE(table->rowCount(), 12);
    QVERIFY(panel.shownSnapshot()->result->rms < before - 0.05);
    for (int r = 0; r < table->rowCount(); ++r)
      QVERIFY(!table->item(r, 0)->text().startsWith("left02"));

    QTemporaryDir out;
    QVERIFY(panel.saveTo(out.path()));
    const auto cam = cubeplan::testbed::readCameraFile(
        QDir(out.path()).filePath("camera_info.yaml").toStdString());
    QCOMPARE(cam.K(0, 0), panel.shownSnapshot()->result->camera.K(0, 0));
  }

  // A missing file becomes a dialog naming it; the other views stay.
  void missingFileIsADialog() {
    CalibrationPanel panel;
    panel.show();
    QStringList files = sampleImages().mid(0, 3);
    files << QStringLiteral("/nonexistent/left99.jpg");
    panel.addFiles(files);
    QTRY_VERIFY_WITH_TIMEOUT(panel.findChild<QMessageBox*>("errorMessage") != nullptr, 60000);
    QVERIFY(panel.findChild<QMessageBox*>("errorMessage")->text().contains("left99.jpg"));
    QTRY_VERIFY_WITH_TIMEOUT(
        panel.shownSnapshot()->views.size() == 3 && !panel.shownSnapshot()->busy, 60000);
    QCOMPARE(panel.viewTable()->rowCount(), 3);
  }

  // Saving before any calibration explains why instead of writing anything.
  void saveWithoutCalibrationIsRefused() {
    CalibrationPanel panel;
    QTemporaryDir out;
    QVERIFY(!panel.saveTo(out.path()));
    QVERIFY(!QFileInfo::exists(QDir(out.path()).filePath("camera.yml")));
  }

  // Closing the panel while the worker is busy neither blocks long nor crashes.
  void destroyWhileBusy() {
    auto* panel = new CalibrationPanel;
    panel->addFiles(sampleImages());
    delete panel;
  }
};

QTEST_MAIN(TestCalibrationPanel)
#include "test_calibration_panel.moc"
